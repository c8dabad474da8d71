//! The discrete planar Cosserat rod: coefficients, the discrete potential V(q), its exact
//! gradient, and the split (drift / kick) dynamics with exactly integrated linear damping.
//!
//! Discrete potential (elastic + rigidity, paper Proposition 1), with u_e = u(s_e, t) and
//! u_i = u(s_i, t):
//!
//! V(q; u) = sum_e 1/2 (EA_e (1 + zeta1 u_e) (nu1_e - 1)^2 + GA_e nu2_e^2) dl0
//!         + sum_{i=1}^{N-1} 1/2 EI_i (1 + zeta2 u_i) kappa_i^2 dl0,
//!
//! nu_e = Q(theta_e)^T (r_{e+1} - r_e) / dl0, kappa_i = (theta_i - theta_{i-1}) / dl0, with
//! EA_e, GA_e at the element centre and EI_i at the node (rod-core geometry). V^e is the part
//! with u = 0, V^r = V - V^e. The forces and couples are -dV/dq exactly:
//!
//! - element internal force, lab frame: n_e = Q(theta_e) (n1, n2), n1 = EA_e (1 + zeta1 u_e)
//!   (nu1 - 1), n2 = GA_e nu2; node e receives +n_e, node e + 1 receives -n_e;
//! - shear-stretch couple on element e: dl0 (n2 nu1 - n1 nu2) (= -dV/dtheta_e through Q);
//! - bending moment at internal node i: m_i = EI_i (1 + zeta2 u_i) kappa_i; element e receives
//!   m_{e+1} - m_e (m_0 = m_N = 0).
//!
//! Kinetic energy T = sum_i 1/2 m_i |v_i|^2 + sum_e 1/2 J_e omega_e^2 with lumped node masses
//! m_i = 1/2 (rho A(s_{i-1/2}) + rho A(s_{i+1/2})) dl0 and element inertias J_e = rho I(s_e) dl0.
//!
//! [`FullRod`] is made of parts with one job each: the read-only [`RodCoefficients`], the
//! [`RodState`] with its pending (fused, lazy) drift, the activation sampler and the forcing
//! plug-ins, the kick's workspace (scratch buffers, the drag predictor, the cache of exact
//! damping factors) and the energy book. The element pass, the drift and the forcing call are
//! free functions of the parts they read and write.

use crate::boundary::{ClampedBase, FIRST_FREE_ELEMENT, FIRST_FREE_NODE};
use crate::config::FullModelConfig;
use crate::error::FullError;
use crate::forcing::{
    damping_lumps, drag_half_coefficients, ActivationSampler, Forcing, KickFactors, Loads, RodView,
    TipLoad,
};
use crate::state::RodState;
use drag_muscle::ActivationLaw;
use rod_core::ansatz::CurvatureAnsatz;
use rod_core::integrate::SplitSystem;
use rod_core::params::RodParams;
use std::sync::Arc;

/// Energies of the rod at one instant [J].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// Kinetic energy T.
    pub kinetic: f64,
    /// Elastic potential V^e (u = 0 rigidities).
    pub elastic: f64,
    /// Muscle (rigidity) potential V^r(q; u(t)) (Proposition 1).
    pub muscle: f64,
}

/// Cumulative energy bookkeeping since the start of the run [J].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// Energy dissipated by linear damping (>= 0), exact for each kick sub-step.
    pub dissipated_damping: f64,
    /// Energy dissipated by drag, -sum F_drag . int v over the kick sub-steps.
    pub dissipated_drag: f64,
    /// Muscle work: sum over kicks of h dV^r/dt(q, t_k) at fixed q (the stage-time quadrature of
    /// int dV^r/dt dt that the splitting itself implies when t is drifted as a coordinate).
    pub muscle_work: f64,
    /// Work of the forcing plug-ins ([`Forcing`]): sum over the kick sub-steps of
    /// F_ext . int v + tau_ext int omega, booked like the drag.
    pub external_work: f64,
}

/// What an output sample and the divergence check read off the rod, in one pass over it
/// ([`FullRod::survey`]): the same values, bit for bit, as [`RodState::is_finite`],
/// [`FullRod::strain_extremes`], [`FullRod::energies`] and [`FullRod::ledger`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Survey {
    /// Every position, velocity, angle, frame and angular velocity is finite.
    pub finite: bool,
    /// Largest |nu1 - 1|, |nu2| over elements and |theta_i - theta_{i-1}| over internal nodes.
    pub extremes: [f64; 3],
    /// Energies at the survey time [J] (zero unless requested).
    pub energies: Energies,
    /// The ledger [J] (zero unless energies were requested).
    pub ledger: EnergyLedger,
}

/// Scratch of [`FullRod::survey`]: per-element and per-node terms, summed in order afterwards
/// (so that the loops computing them vectorise and the sums keep the order of
/// [`FullRod::energies`]).
#[derive(Debug)]
struct SurveyScratch {
    /// kappa_i at the internal nodes (index i, 1..N-1) of the last survey with energies.
    kappa: Vec<f64>,
    e1: Vec<f64>,
    nu2: Vec<f64>,
    elastic_e: Vec<f64>,
    muscle_e: Vec<f64>,
    elastic_n: Vec<f64>,
    muscle_n: Vec<f64>,
    kinetic_n: Vec<f64>,
    kinetic_e: Vec<f64>,
}

impl SurveyScratch {
    fn new(n: usize) -> Self {
        Self {
            kappa: vec![0.0; n],
            e1: vec![0.0; n],
            nu2: vec![0.0; n],
            elastic_e: vec![0.0; n],
            muscle_e: vec![0.0; n],
            elastic_n: vec![0.0; n],
            muscle_n: vec![0.0; n],
            kinetic_n: vec![0.0; n + 1],
            kinetic_e: vec![0.0; n],
        }
    }
}

const CACHE_SLOTS: usize = 4;
const RESYNC_EVERY: u64 = 1024;
const TAYLOR_MAX_ANGLE: f64 = 0.05;
const TAYLOR_SHORT_ANGLE: f64 = 5e-3;
// Taylor coefficients of sin and cos.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const C2: f64 = -0.5;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40320.0;

/// The read-only coefficients of the discrete rod, computed once from the configuration:
/// rigidities, drag factors, lumped masses, inertias and damping, arc lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct RodCoefficients {
    pub(crate) n: usize,
    pub(crate) dl0: f64,
    inv_dl0: f64,
    rod: RodParams,
    clamp: ClampedBase,
    // Element coefficients (N).
    pub(crate) ea: Vec<f64>,
    pub(crate) ga: Vec<f64>,
    pub(crate) zeta1_ea: Vec<f64>,
    drag_c1: Vec<f64>,
    drag_c2: Vec<f64>,
    pub(crate) elem_inertia: Vec<f64>,
    elem_damp: Vec<f64>,
    // Node coefficients (N + 1); ei / zeta2_ei used at internal nodes 1..N-1 only.
    pub(crate) node_mass: Vec<f64>,
    node_damp: Vec<f64>,
    pub(crate) ei: Vec<f64>,
    pub(crate) zeta2_ei: Vec<f64>,
    // Reference arc lengths of the nodes (N + 1) and element centres (N).
    s_node: Vec<f64>,
    s_elem: Vec<f64>,
}

/// c_k / m_k over the entries with m_k > 0 (the clamped node and element are reported with zero
/// mass and inertia, so they drop out) [1/s].
fn damping_rates<'a>(c: &'a [f64], m: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
    c.iter()
        .zip(m)
        .filter(|(_, m)| **m > 0.0)
        .map(|(c, m)| c / m)
}

impl RodCoefficients {
    /// The coefficients of a validated configuration (errors: a custom damping profile's
    /// negative or non-finite coefficient).
    fn new(config: &FullModelConfig) -> Result<Self, FullError> {
        let n = config.n_elements;
        let rod = config.rod;
        let dl0 = rod.length / n as f64;
        let s_elem = |e: usize| (e as f64 + 0.5) * dl0;
        let zeta1 = config.muscle.zeta1;
        let zeta2 = config.muscle.zeta2;
        let ea: Vec<f64> = (0..n).map(|e| rod.ea(s_elem(e))).collect();
        let ga = (0..n).map(|e| rod.ga(s_elem(e))).collect();
        let zeta1_ea = ea.iter().map(|v| zeta1 * v).collect();
        let ei: Vec<f64> = (0..=n)
            .map(|i| {
                if i == 0 || i == n {
                    0.0
                } else {
                    rod.ei(i as f64 * dl0)
                }
            })
            .collect();
        let zeta2_ei = ei.iter().map(|v| zeta2 * v).collect();
        let [drag_c1, drag_c2] = drag_half_coefficients(&config.drag, &rod, n);
        let (mut node_damp, mut elem_damp) = damping_lumps(&config.damping, &rod, n)?;
        let mut node_mass = vec![0.0; n + 1];
        let mut elem_inertia = vec![0.0; n];
        for e in 0..n {
            let m = rod.rho_a(s_elem(e)) * dl0;
            node_mass[e] += 0.5 * m;
            node_mass[e + 1] += 0.5 * m;
            elem_inertia[e] = rod.rho_i(s_elem(e)) * dl0;
        }
        // Clamped degrees of freedom: zero mass marks them in the kick factors.
        node_mass[0] = 0.0;
        node_damp[0] = 0.0;
        elem_inertia[0] = 0.0;
        elem_damp[0] = 0.0;
        Ok(Self {
            n,
            dl0,
            inv_dl0: 1.0 / dl0,
            rod,
            clamp: ClampedBase {
                theta0: config.theta0,
            },
            ea,
            ga,
            zeta1_ea,
            drag_c1,
            drag_c2,
            elem_inertia,
            elem_damp,
            node_mass,
            node_damp,
            ei,
            zeta2_ei,
            s_node: (0..=n).map(|i| i as f64 * dl0).collect(),
            s_elem: (0..n).map(s_elem).collect(),
        })
    }

    /// Number of elements N.
    pub fn n_elements(&self) -> usize {
        self.n
    }

    /// Reference element length dl0 = L0 / N [m].
    pub fn dl0(&self) -> f64 {
        self.dl0
    }

    /// The rod parameters.
    pub fn params(&self) -> &RodParams {
        &self.rod
    }

    /// The clamped base.
    pub fn clamp(&self) -> &ClampedBase {
        &self.clamp
    }

    /// Lumped node masses m_i [kg] (N + 1; node 0, clamped, reported as 0).
    pub fn node_masses(&self) -> &[f64] {
        &self.node_mass
    }

    /// Element rotational inertias J_e = rho I(s_e) dl0 [kg m^2] (N; element 0, clamped, as 0).
    pub fn element_inertias(&self) -> &[f64] {
        &self.elem_inertia
    }

    /// Lumped damping coefficients of the nodes [kg/s] (N + 1) and of the elements
    /// [kg m^2/s] (N), clamped ones reported as 0.
    pub fn damping(&self) -> (&[f64], &[f64]) {
        (&self.node_damp, &self.elem_damp)
    }

    /// Arc lengths of the nodes s_i = i dl0, i = 0..=N [m].
    pub fn node_arc_lengths(&self) -> &[f64] {
        &self.s_node
    }

    /// Arc lengths of the element centres s_e = (e + 1/2) dl0, e = 0..N-1 [m].
    pub fn element_arc_lengths(&self) -> &[f64] {
        &self.s_elem
    }

    /// Largest damping rates (max_i c_i / m_i over nodes, max_e c_e / J_e over elements) [1/s].
    pub fn max_damping_rates(&self) -> [f64; 2] {
        [
            damping_rates(&self.node_damp, &self.node_mass).fold(0.0, f64::max),
            damping_rates(&self.elem_damp, &self.elem_inertia).fold(0.0, f64::max),
        ]
    }

    /// Smallest rotational damping rate min_e c_r,e / J_e [1/s] over the free elements (the
    /// rate at which the kick's exact damping factor exp(-c_r,e h / J_e) relaxes element e's
    /// spin); 0 for an undamped rod, +inf for a rod without free elements. It decides the
    /// safety factor of the `auto` step ([`RodCoefficients::auto_safety`]).
    pub fn min_rotational_damping_rate(&self) -> f64 {
        damping_rates(&self.elem_damp, &self.elem_inertia).fold(f64::INFINITY, f64::min)
    }

    /// Kinetic energy T = sum_i 1/2 m_i |v_i|^2 + sum_e 1/2 J_e omega_e^2 [J] of `st`.
    pub fn kinetic(&self, st: &RodState) -> f64 {
        let mut t = 0.0;
        for i in FIRST_FREE_NODE..=self.n {
            t += 0.5 * self.node_mass[i] * (st.vx[i] * st.vx[i] + st.vy[i] * st.vy[i]);
        }
        for e in FIRST_FREE_ELEMENT..self.n {
            t += 0.5 * self.elem_inertia[e] * st.omega[e] * st.omega[e];
        }
        t
    }

    /// Energies of `st` with the activation `u_elem` at the element centres and `u_node` at
    /// the nodes (V^r with that u) [J].
    fn energies(&self, st: &RodState, u_elem: &[f64], u_node: &[f64]) -> Energies {
        let kinetic = self.kinetic(st);
        let dl0 = self.dl0;
        let (mut elastic, mut muscle) = (0.0, 0.0);
        for e in 0..self.n {
            let [nu1, nu2] = st.element_strain(e, dl0);
            let e1 = nu1 - 1.0;
            elastic += 0.5 * (self.ea[e] * e1 * e1 + self.ga[e] * nu2 * nu2) * dl0;
            muscle += 0.5 * self.zeta1_ea[e] * u_elem[e] * e1 * e1 * dl0;
        }
        for i in 1..self.n {
            let k = st.curvature(i, dl0);
            elastic += 0.5 * self.ei[i] * k * k * dl0;
            muscle += 0.5 * self.zeta2_ei[i] * u_node[i] * k * k * dl0;
        }
        Energies {
            kinetic,
            elastic,
            muscle,
        }
    }

    /// Largest |nu1 - 1|, |nu2| over elements and |theta_i - theta_{i-1}| over internal nodes
    /// of `st`.
    fn strain_extremes(&self, st: &RodState) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for e in 0..self.n {
            let [nu1, nu2] = st.element_strain(e, self.dl0);
            m[0] = m[0].max((nu1 - 1.0).abs());
            m[1] = m[1].max(nu2.abs());
        }
        for i in 1..self.n {
            m[2] = m[2].max((st.theta[i] - st.theta[i - 1]).abs());
        }
        m
    }
}

/// The drifts not yet applied (consecutive drifts commute and are fused) and what the drift
/// needs to pick its frame update.
#[derive(Debug, Clone, Copy)]
struct PendingDrift {
    /// Sum of the drift lengths since the last application [s].
    h: f64,
    /// Drifts applied so far (frames are re-synchronised every `RESYNC_EVERY`).
    applied: u64,
    /// max |omega_e| as of the last kick [rad/s] (+inf after an edit of the state).
    omega_max: f64,
}

/// The kick's scratch buffers (allocated once), the drag predictor and the cache of exact
/// damping factors.
#[derive(Debug)]
struct KickWorkspace {
    // Element pass: internal forces n_e (lab frame, N + 1 with the tip slot), half drag
    // forces (N + 1), bending moments at the nodes (N + 1), shear-stretch couples (N),
    // (nu1 - 1)^2 (N), kappa^2 (N + 1).
    nx: Vec<f64>,
    ny: Vec<f64>,
    fdx: Vec<f64>,
    fdy: Vec<f64>,
    moment: Vec<f64>,
    tau_shear: Vec<f64>,
    e1sq: Vec<f64>,
    k2: Vec<f64>,
    // Assembled forces and couples of `FullRod::generalized_forces`; `tau` doubles as the
    // kick's couple work per element.
    fx: Vec<f64>,
    fy: Vec<f64>,
    tau: Vec<f64>,
    // Work per node of all forces (for the damping account) and of the drag.
    work_damp: Vec<f64>,
    work_drag: Vec<f64>,
    // Forcing accumulators (nodes N + 1, elements N) and their work per degree of freedom.
    ext_fx: Vec<f64>,
    ext_fy: Vec<f64>,
    ext_tau: Vec<f64>,
    work_ext_node: Vec<f64>,
    work_ext_elem: Vec<f64>,
    // Drag predictor: the velocity change of the last kick and its length (0: none yet).
    dvx: Vec<f64>,
    dvy: Vec<f64>,
    last_kick: f64,
    // Exact damping factors of the last few distinct sub-step lengths.
    cache: Vec<KickFactors>,
    cache_next: usize,
}

impl KickWorkspace {
    fn new(n: usize) -> Self {
        Self {
            nx: vec![0.0; n + 1],
            ny: vec![0.0; n + 1],
            fdx: vec![0.0; n + 1],
            fdy: vec![0.0; n + 1],
            moment: vec![0.0; n + 1],
            tau_shear: vec![0.0; n],
            e1sq: vec![0.0; n],
            k2: vec![0.0; n + 1],
            fx: vec![0.0; n + 1],
            fy: vec![0.0; n + 1],
            tau: vec![0.0; n],
            work_damp: vec![0.0; n + 1],
            work_drag: vec![0.0; n + 1],
            ext_fx: vec![0.0; n + 1],
            ext_fy: vec![0.0; n + 1],
            ext_tau: vec![0.0; n],
            work_ext_node: vec![0.0; n + 1],
            work_ext_elem: vec![0.0; n],
            dvx: vec![0.0; n + 1],
            dvy: vec![0.0; n + 1],
            last_kick: 0.0,
            cache: Vec::with_capacity(CACHE_SLOTS),
            cache_next: 0,
        }
    }

    /// Index in the cache of the exact damping factors of sub-step `h` (computed on a miss).
    fn factors_index(&mut self, coef: &RodCoefficients, h: f64) -> usize {
        if let Some(k) = self.cache.iter().position(|f| f.h.to_bits() == h.to_bits()) {
            return k;
        }
        let f = KickFactors::new(
            h,
            &coef.node_mass,
            &coef.node_damp,
            &coef.elem_inertia,
            &coef.elem_damp,
        );
        if self.cache.len() < CACHE_SLOTS {
            self.cache.push(f);
            self.cache.len() - 1
        } else {
            let k = self.cache_next;
            self.cache[k] = f;
            self.cache_next = (k + 1) % CACHE_SLOTS;
            k
        }
    }
}

/// The energy book: the ledger, and the damping account D = damp_accum + force_work -
/// (T - kinetic0), since T changes only in kicks, where dT = F . int v - dD exactly.
#[derive(Debug, Clone, Copy, Default)]
struct EnergyBook {
    ledger: EnergyLedger,
    force_work: f64,
    damp_accum: f64,
    kinetic0: f64,
    rebase_kinetic: bool,
}

impl EnergyBook {
    /// Opens the damping account at the kinetic energy of `st` if it was closed.
    #[inline(always)]
    fn rebase(&mut self, coef: &RodCoefficients, st: &RodState) {
        if self.rebase_kinetic {
            self.kinetic0 = coef.kinetic(st);
            self.rebase_kinetic = false;
        }
    }

    /// D_damp = (sum over kicks of F . int v) - (T - T_0) plus what was booked before the last
    /// edit of the state.
    fn dissipated_damping(&mut self, coef: &RodCoefficients, st: &RodState) -> f64 {
        self.rebase(coef, st);
        self.damp_accum + self.force_work - (coef.kinetic(st) - self.kinetic0)
    }
}

/// The discretised rod with its forcing, implementing [`SplitSystem`].
#[derive(Debug)]
pub struct FullRod {
    /// Instruction set of the kick (the best the CPU has; see [`FullRod::set_simd`]).
    arch: pulp::Arch,
    coef: RodCoefficients,
    state: RodState,
    drift: PendingDrift,
    activation: ActivationSampler,
    forcings: Vec<Arc<dyn Forcing>>,
    work: KickWorkspace,
    book: EnergyBook,
    scratch: SurveyScratch,
}

impl FullRod {
    /// The rod of a validated configuration, in its initial state (curvature from
    /// `config.initial`, activation from `config.activation`, damping lumped from
    /// `config.damping`, forcings `config.forcings` then the `tip_force` shorthand).
    ///
    /// Errors: the configuration's ([`FullModelConfig::validate`]) and a custom damping
    /// profile's negative or non-finite coefficient ([`FullError::Param`]).
    pub fn new(config: &FullModelConfig) -> Result<Self, FullError> {
        let init = config.initial.clone();
        Self::with_curvature(config, move |s| init.eval(s))
    }

    /// As [`FullRod::new`] but with any initial curvature function kappa(s) [1/m] (the
    /// configuration's `initial` is ignored).
    pub fn with_curvature(
        config: &FullModelConfig,
        kappa: impl Fn(f64) -> f64,
    ) -> Result<Self, FullError> {
        config.validate()?;
        let n = config.n_elements;
        let dl0 = config.rod.length / n as f64;
        let clamp = ClampedBase {
            theta0: config.theta0,
        };
        let state = clamp.initial_state(n, dl0, &kappa)?;
        let coef = RodCoefficients::new(config)?;
        let activation = ActivationSampler::new(config.activation.clone(), n, dl0);
        let mut forcings = config.forcings.clone();
        if config.tip_force != [0.0, 0.0] {
            forcings.push(Arc::new(TipLoad {
                force: config.tip_force,
            }));
        }
        Ok(Self {
            arch: pulp::Arch::new(),
            coef,
            state,
            drift: PendingDrift {
                h: 0.0,
                applied: 0,
                omega_max: 0.0,
            },
            activation,
            forcings,
            work: KickWorkspace::new(n),
            book: EnergyBook::default(),
            scratch: SurveyScratch::new(n),
        })
    }

    /// As [`FullRod::with_curvature`] with the initial curvature phi(s; q) of any curvature
    /// ansatz (e.g. rod-core's `Lorentzian` with q = [mu, eps]). Errors: q outside the
    /// ansatz's domain, and those of [`FullRod::new`].
    pub fn with_ansatz<A: CurvatureAnsatz<N>, const N: usize>(
        config: &FullModelConfig,
        ansatz: &A,
        q: &[f64; N],
    ) -> Result<Self, FullError> {
        ansatz.check(q)?;
        Self::with_curvature(config, |s| ansatz.value(s, q))
    }

    /// Replaces the activation by any law u(s, t): none, the stiffening wave (the fast path,
    /// one exp per stage) or a custom [`drag_muscle::Activation`] (evaluated at the element
    /// centres and nodes at each stage). The muscle work booked so far is kept.
    pub fn set_activation(&mut self, law: impl Into<ActivationLaw>) {
        self.activation = ActivationSampler::new(law.into(), self.coef.n, self.coef.dl0);
    }

    /// Estimate of the largest stable step of position Verlet for this rod [s]:
    /// 2 / omega_bound, omega_bound the Gershgorin bound on the undamped frequencies of the rod
    /// linearised about its unstrained state with the muscles fully stiffened (u = 1:
    /// EA (1 + zeta1), EI (1 + zeta2)) when an activation law is set, and u = 0 for a passive
    /// rod; the damping, integrated exactly by the kick, does not limit it (see
    /// [`crate::stability`]). Paper arm, N = 100: 1.51e-4 s active, 3.62e-4 s passive.
    pub fn stable_dt(&self) -> f64 {
        let u_max = if self.activation.is_none() { 0.0 } else { 1.0 };
        self.coef.stable_dt(u_max)
    }

    /// The `auto` time step of this rod for samples every `output_interval` [s]:
    /// [`crate::stability::grid_dt`] of [`FullRod::stable_dt`] with the rod's safety factor
    /// [`RodCoefficients::auto_safety`] (0.9; 0.4 for undamped rotations), the largest step
    /// below safety x stable_dt that divides the interval. Paper arm, 1 ms samples: 1e-3/8 s
    /// active, 1e-3/4 s passive. `output_interval` positive and finite (validated by callers).
    pub fn auto_dt(&self, output_interval: f64) -> f64 {
        crate::stability::grid_dt(self.stable_dt(), output_interval, self.coef.auto_safety())
    }

    /// The activation law.
    pub fn activation_law(&self) -> &ActivationLaw {
        self.activation.law()
    }

    /// The activation sampled at time `t` [s]: u and du/dt at the element centres
    /// ([`FullRod::element_arc_lengths`]) and at the nodes ([`FullRod::node_arc_lengths`]),
    /// exactly the values the potential and the kick use.
    pub fn activation_at(&mut self, t: f64) -> &ActivationSampler {
        self.activation.update(t);
        &self.activation
    }

    /// Appends a forcing plug-in (applied after the existing ones at every kick; its work is
    /// booked from the next kick on). Errors: [`Forcing::validate`]'s.
    pub fn add_forcing(&mut self, forcing: Arc<dyn Forcing>) -> Result<(), FullError> {
        forcing.validate()?;
        self.forcings.push(forcing);
        Ok(())
    }

    /// The forcing plug-ins, in the order they are applied.
    pub fn forcings(&self) -> &[Arc<dyn Forcing>] {
        &self.forcings
    }

    /// The read-only coefficients (masses, inertias, damping lumps, arc lengths).
    pub fn coefficients(&self) -> &RodCoefficients {
        &self.coef
    }

    /// Number of elements N.
    pub fn n_elements(&self) -> usize {
        self.coef.n
    }

    /// Reference element length dl0 = L0 / N [m].
    pub fn dl0(&self) -> f64 {
        self.coef.dl0
    }

    /// The rod parameters.
    pub fn params(&self) -> &RodParams {
        &self.coef.rod
    }

    /// The state (applies a pending drift first: consecutive drifts are fused and applied
    /// lazily, at the next kick or read, which is why this takes `&mut self`).
    pub fn state(&mut self) -> &RodState {
        self.flush_drift();
        &self.state
    }

    /// Mutable state (for tests and custom initial conditions). Keep frames in sync with the
    /// angles ([`RodState::sync_frames`]); the clamp is re-imposed by [`FullRod::apply_clamp`].
    pub fn state_mut(&mut self) -> &mut RodState {
        self.flush_drift();
        self.drift.omega_max = f64::INFINITY;
        // Velocities may be edited: restart the drag predictor, close the damping account with
        // the kinetic energy before the edit and re-open it after.
        self.work.last_kick = 0.0;
        self.book.damp_accum = self.book.dissipated_damping(&self.coef, &self.state);
        self.book.force_work = 0.0;
        self.book.rebase_kinetic = true;
        &mut self.state
    }

    /// Re-imposes the clamped base on the state.
    pub fn apply_clamp(&mut self) {
        self.coef.clamp.apply(&mut self.state);
    }

    /// Cumulative dissipation, muscle work and external work.
    pub fn ledger(&mut self) -> EnergyLedger {
        self.flush_drift();
        let mut l = self.book.ledger;
        l.dissipated_damping = self.book.dissipated_damping(&self.coef, &self.state);
        l
    }

    /// Resets the ledger to zero.
    pub fn reset_ledger(&mut self) {
        self.book = EnergyBook {
            rebase_kinetic: true,
            ..EnergyBook::default()
        };
    }

    /// Arc lengths of the internal nodes s_i = i dl0, i = 1..N-1 [m] (where curvature lives).
    pub fn internal_arc_lengths(&self) -> Vec<f64> {
        (1..self.coef.n).map(|i| i as f64 * self.coef.dl0).collect()
    }

    /// Voronoi lengths of the internal nodes [m] (all dl0 on the uniform grid): the quadrature
    /// weights of int kappa^2 ds that the potential uses, for the (mu, eps) projection.
    pub fn voronoi_weights(&self) -> Vec<f64> {
        vec![self.coef.dl0; self.coef.n - 1]
    }

    /// Arc lengths of the nodes s_i = i dl0, i = 0..=N [m].
    pub fn node_arc_lengths(&self) -> Vec<f64> {
        self.coef.s_node.clone()
    }

    /// Arc lengths of the element centres s_e = (e + 1/2) dl0, e = 0..N-1 [m].
    pub fn element_arc_lengths(&self) -> &[f64] {
        &self.coef.s_elem
    }

    /// Lumped node masses [kg] (node 0, clamped, reported as 0).
    pub fn node_masses(&self) -> &[f64] {
        &self.coef.node_mass
    }

    /// Element rotational inertias J_e = rho I(s_e) dl0 [kg m^2] (element 0, clamped, as 0).
    pub fn element_inertias(&self) -> &[f64] {
        &self.coef.elem_inertia
    }

    /// Largest damping rates (max_i c_i / m_i over nodes, max_e c_e / J_e over elements) [1/s].
    pub fn max_damping_rates(&self) -> [f64; 2] {
        self.coef.max_damping_rates()
    }

    /// Energies at time `t` [s] (V^r with u(t)).
    pub fn energies(&mut self, t: f64) -> Energies {
        self.flush_drift();
        self.activation.update(t);
        self.coef.energies(
            &self.state,
            self.activation.u_elements(),
            self.activation.u_nodes(),
        )
    }

    /// Total potential V = V^e + V^r at time `t` [J] (the function whose gradient the forces are).
    pub fn potential(&mut self, t: f64) -> f64 {
        let e = self.energies(t);
        e.elastic + e.muscle
    }

    /// Forces at time `t` with the current state: node forces (fx, fy) [N] (N + 1 entries, node 0
    /// reported as 0) and element couples tau [N m] (N entries, element 0 as 0). Internal
    /// (= -dV/dq), drag and forcing plug-ins together (the plug-ins seeing the current
    /// velocities); with zero velocity and no forcings they are exactly -dV/dq. Returns also
    /// dV^r/dt at fixed q [W]. Same code as the kick.
    pub fn generalized_forces(&mut self, t: f64) -> (&[f64], &[f64], &[f64], f64) {
        self.flush_drift();
        let (coef, st, w) = (&self.coef, &self.state, &mut self.work);
        let pw = element_pass(coef, st, &mut self.activation, w, t, 0.0);
        let ext = !self.forcings.is_empty();
        if ext {
            apply_forcings(&self.forcings, coef, st, w, t, 0.0);
        }
        let n = coef.n;
        w.fx[0] = 0.0;
        w.fy[0] = 0.0;
        for i in FIRST_FREE_NODE..=n {
            let [mut fx, mut fy, _, _] = node_force(&w.nx, &w.ny, &w.fdx, &w.fdy, i);
            if ext {
                fx += w.ext_fx[i];
                fy += w.ext_fy[i];
            }
            w.fx[i] = fx;
            w.fy[i] = fy;
        }
        w.tau[0] = 0.0;
        for e in FIRST_FREE_ELEMENT..n {
            let mut c = element_couple(&w.tau_shear, &w.moment, e);
            if ext {
                c += w.ext_tau[e];
            }
            w.tau[e] = c;
        }
        (&w.fx, &w.fy, &w.tau, pw)
    }

    /// One pass over the rod at time `t` [s] for an output sample and the divergence check:
    /// finiteness of the state, the strain extremes and, with `energies`, the energies (V^r
    /// with u(t)) and the ledger. Bit for bit the values of [`RodState::is_finite`],
    /// [`FullRod::strain_extremes`], [`FullRod::energies`] and [`FullRod::ledger`], at a
    /// fraction of their cost (one strain pass, loops that vectorise, no allocation).
    pub fn survey(&mut self, t: f64, energies: bool) -> Survey {
        let arch = self.arch;
        arch.dispatch(SurveyOp {
            rod: self,
            t,
            energies,
        })
    }

    /// The curvature kappa_i = (theta_i - theta_{i-1}) / dl0 [1/m] at the internal nodes
    /// i = 1..N-1 as of the last [`FullRod::survey`] with energies (what
    /// [`RodState::curvature`] gives for that state).
    pub(crate) fn surveyed_curvature(&self) -> &[f64] {
        &self.scratch.kappa[1..self.coef.n]
    }

    /// The body of [`FullRod::survey`], inlined into each instruction-set variant.
    #[inline(always)]
    fn survey_body(&mut self, t: f64, energies: bool) -> Survey {
        self.flush_drift();
        let Self {
            coef,
            state: st,
            activation,
            book,
            scratch: w,
            ..
        } = self;
        let n = coef.n;
        let dl0 = coef.dl0;
        let finite = [
            &st.x, &st.y, &st.vx, &st.vy, &st.theta, &st.c, &st.s, &st.omega,
        ]
        .iter()
        .all(|v| all_finite(v));
        let (x, y) = (&st.x[..=n], &st.y[..=n]);
        let (fc, fs) = (&st.c[..n], &st.s[..n]);
        let theta = &st.theta[..n];
        let (e1, nu2) = (&mut w.e1[..n], &mut w.nu2[..n]);
        for e in 0..n {
            let dx = x[e + 1] - x[e];
            let dy = y[e + 1] - y[e];
            let (c, s) = (fc[e], fs[e]);
            // As RodState::element_strain.
            e1[e] = (c * dx + s * dy) / dl0 - 1.0;
            nu2[e] = (c * dy - s * dx) / dl0;
        }
        // theta_i - theta_{i-1} at the internal nodes (index i, 1..N-1).
        let dth = &mut w.kappa[..n];
        for i in 1..n {
            dth[i] = theta[i] - theta[i - 1];
        }
        let extremes = [max_abs(e1), max_abs(nu2), max_abs(&dth[1..])];
        if !energies {
            return Survey {
                finite,
                extremes,
                ..Survey::default()
            };
        }
        activation.update(t);
        let u_e = &activation.u_elements()[..n];
        let u_n = &activation.u_nodes()[..n];
        let (ea, ga, z1) = (&coef.ea[..n], &coef.ga[..n], &coef.zeta1_ea[..n]);
        let (el_e, mu_e) = (&mut w.elastic_e[..n], &mut w.muscle_e[..n]);
        for e in 0..n {
            // As RodCoefficients::energies.
            let (a, b) = (e1[e], nu2[e]);
            el_e[e] = 0.5 * (ea[e] * a * a + ga[e] * b * b) * dl0;
            mu_e[e] = 0.5 * z1[e] * u_e[e] * a * a * dl0;
        }
        let (ei, z2) = (&coef.ei[..n], &coef.zeta2_ei[..n]);
        let (el_n, mu_n) = (&mut w.elastic_n[..n], &mut w.muscle_n[..n]);
        let kap = &mut w.kappa[..n];
        for i in 1..n {
            // As RodState::curvature (kap holds theta_i - theta_{i-1} here).
            let k = kap[i] / dl0;
            kap[i] = k;
            el_n[i] = 0.5 * ei[i] * k * k * dl0;
            mu_n[i] = 0.5 * z2[i] * u_n[i] * k * k * dl0;
        }
        let (m, vx, vy) = (&coef.node_mass[..=n], &st.vx[..=n], &st.vy[..=n]);
        let kin_n = &mut w.kinetic_n[..=n];
        for i in FIRST_FREE_NODE..n + 1 {
            kin_n[i] = 0.5 * m[i] * (vx[i] * vx[i] + vy[i] * vy[i]);
        }
        let (jj, om) = (&coef.elem_inertia[..n], &st.omega[..n]);
        let kin_e = &mut w.kinetic_e[..n];
        for e in FIRST_FREE_ELEMENT..n {
            kin_e[e] = 0.5 * jj[e] * om[e] * om[e];
        }
        // The sums in the order of RodCoefficients::energies (elements, then nodes) and
        // ::kinetic (nodes 1..=N, then elements 1..N-1), the three chains side by side.
        let (mut elastic, mut muscle, mut kinetic) = (0.0, 0.0, 0.0);
        let kin_free_n = &kin_n[FIRST_FREE_NODE..];
        for e in 0..n {
            elastic += el_e[e];
            muscle += mu_e[e];
            kinetic += kin_free_n[e];
        }
        for i in 1..n {
            elastic += el_n[i];
            muscle += mu_n[i];
            kinetic += kin_e[i];
        }
        // As EnergyBook::dissipated_damping, with this kinetic energy.
        book.rebase(coef, st);
        let mut ledger = book.ledger;
        ledger.dissipated_damping = book.damp_accum + book.force_work - (kinetic - book.kinetic0);
        Survey {
            finite,
            extremes,
            energies: Energies {
                kinetic,
                elastic,
                muscle,
            },
            ledger,
        }
    }

    /// The state for a first-order integrator to overwrite (crate-private: unlike
    /// [`FullRod::state_mut`] it leaves the energy book alone, which a first-order run does
    /// not use). Keep the frames in sync with the angles.
    pub(crate) fn state_for_ode(&mut self) -> &mut RodState {
        self.flush_drift();
        self.drift.omega_max = f64::INFINITY;
        &mut self.state
    }

    /// The first-order dynamics of the free degrees of freedom at time `t` [s] and the current
    /// state: accelerations a_i = (F_i - c_i v_i) / m_i of nodes 1..=N into `ax`, `ay` and
    /// alpha_e = (tau_e - c_e omega_e) / J_e of elements 1..N-1 into `alpha` (entries of the
    /// clamped node 0 and element 0 untouched), with F, tau the rod's forces, drag at the
    /// current velocities and the forcing plug-ins (the code of [`FullRod::generalized_forces`])
    /// and the linear damping c v explicit. Returns the ledger's rates [W]:
    /// [sum c v^2 (damping), -sum F_drag . v (drag), dV^r/dt at fixed q (muscle),
    /// sum F_ext . v + tau_ext omega (forcings)].
    pub(crate) fn ode_accelerations(
        &mut self,
        t: f64,
        ax: &mut [f64],
        ay: &mut [f64],
        alpha: &mut [f64],
    ) -> [f64; 4] {
        self.flush_drift();
        let (coef, st, w) = (&self.coef, &self.state, &mut self.work);
        let pw = element_pass(coef, st, &mut self.activation, w, t, 0.0);
        let ext = !self.forcings.is_empty();
        if ext {
            apply_forcings(&self.forcings, coef, st, w, t, 0.0);
        }
        let n = coef.n;
        let (mut damp, mut drag, mut work) = (0.0, 0.0, 0.0);
        for i in FIRST_FREE_NODE..=n {
            let [mut fx, mut fy, gx, gy] = node_force(&w.nx, &w.ny, &w.fdx, &w.fdy, i);
            let (vx, vy) = (st.vx[i], st.vy[i]);
            if ext {
                fx += w.ext_fx[i];
                fy += w.ext_fy[i];
                work += w.ext_fx[i] * vx + w.ext_fy[i] * vy;
            }
            let (m, c) = (coef.node_mass[i], coef.node_damp[i]);
            ax[i] = (fx - c * vx) / m;
            ay[i] = (fy - c * vy) / m;
            damp += c * (vx * vx + vy * vy);
            drag -= gx * vx + gy * vy;
        }
        for e in FIRST_FREE_ELEMENT..n {
            let mut tau = element_couple(&w.tau_shear, &w.moment, e);
            let om = st.omega[e];
            if ext {
                tau += w.ext_tau[e];
                work += w.ext_tau[e] * om;
            }
            let (j, c) = (coef.elem_inertia[e], coef.elem_damp[e]);
            alpha[e] = (tau - c * om) / j;
            damp += c * om * om;
        }
        [damp, drag, pw, work]
    }

    /// Largest |nu1 - 1|, |nu2| over elements and |theta_i - theta_{i-1}| over internal nodes.
    pub fn strain_extremes(&mut self) -> [f64; 3] {
        self.flush_drift();
        self.coef.strain_extremes(&self.state)
    }

    #[inline(always)]
    fn flush_drift(&mut self) {
        let h = self.drift.h;
        if h != 0.0 {
            self.drift.h = 0.0;
            apply_drift(self.coef.n, &mut self.state, &mut self.drift, h);
        }
    }
}

/// Zeroes the forcing accumulators of `w` and lets every plug-in add its loads at stage time
/// `t` (velocities predicted with `pred`, see [`RodView::mid_kick_velocity`]).
fn apply_forcings(
    forcings: &[Arc<dyn Forcing>],
    coef: &RodCoefficients,
    st: &RodState,
    w: &mut KickWorkspace,
    t: f64,
    pred: f64,
) {
    w.ext_fx.fill(0.0);
    w.ext_fy.fill(0.0);
    w.ext_tau.fill(0.0);
    let view = RodView {
        state: st,
        params: &coef.rod,
        dl0: coef.dl0,
        node_mass: &coef.node_mass,
        element_inertia: &coef.elem_inertia,
        s_nodes: &coef.s_node,
        s_elements: &coef.s_elem,
        dvx: &w.dvx,
        dvy: &w.dvy,
        pred,
    };
    let mut loads = Loads {
        fx: &mut w.ext_fx,
        fy: &mut w.ext_fy,
        tau: &mut w.ext_tau,
    };
    for f in forcings {
        f.apply(t, &view, &mut loads);
    }
}

/// Element and internal-node pass at stage time `t`: element internal forces n_e (lab frame),
/// half drag forces per element, shear-stretch couples and bending moments (see the module
/// docs), into `w`. The drag uses the node velocities v + pred dv, dv the velocity change of
/// the previous kick (pred = h / (2 h_last) predicts the mid-kick velocity to O(h^2), so that
/// the drag is second order; pred = 0 uses the current velocities). Returns dV^r/dt at fixed
/// q [W]: 1/2 dl0 (sum_e zeta1 EA_e (nu1 - 1)^2 du_e/dt + sum_i zeta2 EI_i kappa_i^2 du_i/dt).
#[inline(always)]
fn element_pass(
    coef: &RodCoefficients,
    st: &RodState,
    activation: &mut ActivationSampler,
    w: &mut KickWorkspace,
    t: f64,
    pred: f64,
) -> f64 {
    let n = coef.n;
    let dl0 = coef.dl0;
    let inv = coef.inv_dl0;
    activation.update(t);
    let u_e = &activation.u_elements()[..n];
    let u_n = &activation.u_nodes()[..=n];
    let (x, y) = (&st.x[..=n], &st.y[..=n]);
    let (vx, vy) = (&st.vx[..=n], &st.vy[..=n]);
    let (dvx, dvy) = (&w.dvx[..=n], &w.dvy[..=n]);
    let (fc, fs) = (&st.c[..n], &st.s[..n]);
    let theta = &st.theta[..n];
    let (ea, ga, z1) = (&coef.ea[..n], &coef.ga[..n], &coef.zeta1_ea[..n]);
    let (c1, c2) = (&coef.drag_c1[..n], &coef.drag_c2[..n]);
    let (nx, ny) = (&mut w.nx[..=n], &mut w.ny[..=n]);
    let (fdx, fdy) = (&mut w.fdx[..=n], &mut w.fdy[..=n]);
    let tau_s = &mut w.tau_shear[..n];
    let e1sq = &mut w.e1sq[..n];
    for e in 0..n {
        let dx = x[e + 1] - x[e];
        let dy = y[e + 1] - y[e];
        let (c, s) = (fc[e], fs[e]);
        let nu1 = (c * dx + s * dy) * inv;
        let nu2 = (c * dy - s * dx) * inv;
        let e1 = nu1 - 1.0;
        let n1 = (ea[e] + z1[e] * u_e[e]) * e1;
        let n2 = ga[e] * nu2;
        nx[e] = c * n1 - s * n2;
        ny[e] = s * n1 + c * n2;
        tau_s[e] = dl0 * (n2 * nu1 - n1 * nu2);
        e1sq[e] = e1 * e1;
        // Drag from the node-average velocity, in the element frame.
        let wx = vx[e] + vx[e + 1] + pred * (dvx[e] + dvx[e + 1]);
        let wy = vy[e] + vy[e + 1] + pred * (dvy[e] + dvy[e + 1]);
        let w1 = c * wx + s * wy;
        let w2 = c * wy - s * wx;
        let f1 = -c1[e] * w1.abs() * w1;
        let f2 = -c2[e] * w2.abs() * w2;
        fdx[e] = c * f1 - s * f2;
        fdy[e] = s * f1 + c * f2;
    }
    // The free tip: no boundary force n(L) beyond the last element (point loads are
    // forcing plug-ins).
    nx[n] = 0.0;
    ny[n] = 0.0;
    fdx[n] = 0.0;
    fdy[n] = 0.0;
    let (ei, z2) = (&coef.ei[..=n], &coef.zeta2_ei[..=n]);
    let moment = &mut w.moment[..=n];
    let k2 = &mut w.k2[..=n];
    moment[0] = 0.0;
    moment[n] = 0.0;
    for i in 1..n {
        let k = (theta[i] - theta[i - 1]) * inv;
        moment[i] = (ei[i] + z2[i] * u_n[i]) * k;
        k2[i] = k * k;
    }
    if activation.is_none() {
        return 0.0;
    }
    let du_e = &activation.du_elements()[..n];
    let du_n = &activation.du_nodes()[..=n];
    0.5 * dl0 * (dot3(z1, &w.e1sq[..n], du_e) + dot3(&z2[1..n], &k2[1..n], &du_n[1..n]))
}

/// r_i += h v_i (nodes 1..N), theta_e += h omega_e and the frame rotated by the angle
/// a = h omega_e (elements 1..N-1): cos a, sin a from their Taylor polynomials of degree 6
/// and 5 for max |a| <= 5e-3 (error below 2e-20), of degree 8 and 7 for max |a| <= 0.05
/// (below 6e-18), else from sin_cos; frames are recomputed from the angles every 1024
/// drifts to stop round-off drift.
#[inline(always)]
fn apply_drift(n: usize, st: &mut RodState, drift: &mut PendingDrift, h: f64) {
    {
        let (x, y) = (&mut st.x[..=n], &mut st.y[..=n]);
        let (vx, vy) = (&st.vx[..=n], &st.vy[..=n]);
        for i in FIRST_FREE_NODE..=n {
            x[i] += h * vx[i];
            y[i] += h * vy[i];
        }
    }
    let omega = &st.omega[..n];
    let theta = &mut st.theta[..n];
    let (fc, fs) = (&mut st.c[..n], &mut st.s[..n]);
    let amax = drift.omega_max * h.abs();
    if amax <= TAYLOR_SHORT_ANGLE {
        // Degrees 6 and 5: errors below a^8/8! and a^7/7! (< 2e-20 for |a| <= 5e-3).
        for e in FIRST_FREE_ELEMENT..n {
            let a = omega[e] * h;
            theta[e] += a;
            let a2 = a * a;
            let sn = a * (1.0 + a2 * (S3 + a2 * S5));
            let cs = 1.0 + a2 * (C2 + a2 * (C4 + a2 * C6));
            let (c0, s0) = (fc[e], fs[e]);
            fc[e] = c0 * cs - s0 * sn;
            fs[e] = s0 * cs + c0 * sn;
        }
    } else if amax <= TAYLOR_MAX_ANGLE {
        for e in FIRST_FREE_ELEMENT..n {
            let a = omega[e] * h;
            theta[e] += a;
            let a2 = a * a;
            let sn = a * (1.0 + a2 * (S3 + a2 * (S5 + a2 * S7)));
            let cs = 1.0 + a2 * (C2 + a2 * (C4 + a2 * (C6 + a2 * C8)));
            let (c0, s0) = (fc[e], fs[e]);
            fc[e] = c0 * cs - s0 * sn;
            fs[e] = s0 * cs + c0 * sn;
        }
    } else {
        for e in FIRST_FREE_ELEMENT..n {
            theta[e] += omega[e] * h;
            let (sn, cs) = theta[e].sin_cos();
            fc[e] = cs;
            fs[e] = sn;
        }
    }
    drift.applied += 1;
    if drift.applied.is_multiple_of(RESYNC_EVERY) {
        st.sync_frames();
    }
}

impl SplitSystem for FullRod {
    /// The flow of T for a time `h`: r_i += h v_i, theta_e += h omega_e (frames rotated with
    /// them). Drifts commute, so consecutive drifts (the two half drifts of position Verlet
    /// across a step boundary) are fused and applied at the next kick or state read.
    fn drift(&mut self, h: f64) {
        self.drift.h += h;
    }

    /// Velocities from the forces at stage time `t`, with the linear damping integrated
    /// exactly: v <- E v + P F, int v = Q v + R F ([`KickFactors`]); books the work F . int v
    /// of all other forces (the damping dissipation of the sub-step is F . int v - dT, summed
    /// over the run by [`FullRod::ledger`] as sum F . int v - (T - T_0)), the drag dissipation
    /// -F_drag . int v, the forcings' work F_ext . int v and the muscle work h dV^r/dt.
    fn kick(&mut self, t: f64, h: f64) {
        let arch = self.arch;
        arch.dispatch(KickOp { rod: self, t, h });
    }
}

/// One kick as a [`pulp::WithSimd`] operation: [`FullRod::kick_body`] (and the element pass
/// and pending drift it runs) is compiled once per instruction set and picked at run time.
struct KickOp<'a> {
    rod: &'a mut FullRod,
    t: f64,
    h: f64,
}

impl pulp::WithSimd for KickOp<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        // Without forcing plug-ins the kick is compiled without their accumulators.
        if self.rod.forcings.is_empty() {
            self.rod.kick_body::<false>(self.t, self.h);
        } else {
            self.rod.kick_body::<true>(self.t, self.h);
        }
    }
}

/// [`FullRod::survey`] as a [`pulp::WithSimd`] operation (as [`KickOp`]).
struct SurveyOp<'a> {
    rod: &'a mut FullRod,
    t: f64,
    energies: bool,
}

impl pulp::WithSimd for SurveyOp<'_> {
    type Output = Survey;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Survey {
        self.rod.survey_body(self.t, self.energies)
    }
}

impl FullRod {
    /// Instruction set of the kick: the best the CPU offers (`true`, the default; AVX2 or
    /// AVX-512 where available) or the portable baseline (`false`). Both give the same bits
    /// (no fused multiply-add is used); the switch is for tests and for measuring the gain.
    pub fn set_simd(&mut self, on: bool) {
        self.arch = if on {
            pulp::Arch::new()
        } else {
            pulp::Arch::Scalar
        };
    }

    /// The kick of [`SplitSystem::kick`] (see there), inlined into each instruction-set variant;
    /// `EXT`: with the forcing plug-ins' loads and work.
    #[inline(always)]
    fn kick_body<const EXT: bool>(&mut self, t: f64, h: f64) {
        self.flush_drift();
        let Self {
            coef,
            state,
            drift,
            activation,
            forcings,
            work: w,
            book,
            ..
        } = self;
        book.rebase(coef, state);
        // Drag at the predicted mid-kick velocity v + (h/2) dv_last / h_last (second order).
        let pred = if w.last_kick != 0.0 {
            0.5 * h / w.last_kick
        } else {
            0.0
        };
        w.last_kick = h;
        let pw = element_pass(coef, state, activation, w, t, pred);
        book.ledger.muscle_work += h * pw;
        if EXT {
            apply_forcings(forcings, coef, state, w, t, pred);
        }
        let k = w.factors_index(coef, h);
        let n = coef.n;
        let f = &w.cache[k];
        let st = state;
        // Free nodes 1..=N and free elements 1..N-1 as equal-length slices (j = i - 1), so
        // that the loops carry no bounds checks and vectorise.
        let nn = n;
        let (vx, vy) = (&mut st.vx[1..=n], &mut st.vy[1..=n]);
        let (nx1, nx0) = (&w.nx[1..=n], &w.nx[..n]);
        let (ny1, ny0) = (&w.ny[1..=n], &w.ny[..n]);
        let (gx1, gx0) = (&w.fdx[1..=n], &w.fdx[..n]);
        let (gy1, gy0) = (&w.fdy[1..=n], &w.fdy[..n]);
        let (ke, kp) = (&f.node_e[1..=n], &f.node_p[1..=n]);
        let (kq, kr) = (&f.node_q[1..=n], &f.node_r[1..=n]);
        let (wd, wg) = (&mut w.work_damp[1..=n], &mut w.work_drag[1..=n]);
        let (dvx, dvy) = (&mut w.dvx[1..=n], &mut w.dvy[1..=n]);
        let (ex, ey) = (&w.ext_fx[1..=n], &w.ext_fy[1..=n]);
        let we = &mut w.work_ext_node[1..=n];
        for j in 0..nn {
            // F_i = n_i - n_{i-1} + F^d_{i-1} + F^d_i (see node_force) + F^ext_i.
            let gx = gx0[j] + gx1[j];
            let gy = gy0[j] + gy1[j];
            let mut fxi = nx1[j] - nx0[j] + gx;
            let mut fyi = ny1[j] - ny0[j] + gy;
            if EXT {
                fxi += ex[j];
                fyi += ey[j];
            }
            let (v0x, v0y) = (vx[j], vy[j]);
            let nvx = ke[j] * v0x + kp[j] * fxi;
            let nvy = ke[j] * v0y + kp[j] * fyi;
            let ivx = kq[j] * v0x + kr[j] * fxi;
            let ivy = kq[j] * v0y + kr[j] * fyi;
            wd[j] = fxi * ivx + fyi * ivy;
            wg[j] = -(gx * ivx + gy * ivy);
            if EXT {
                we[j] = ex[j] * ivx + ey[j] * ivy;
            }
            dvx[j] = nvx - v0x;
            dvy[j] = nvy - v0y;
            vx[j] = nvx;
            vy[j] = nvy;
        }
        let ne = n - 1;
        let omega = &mut st.omega[1..n];
        let (ee, ep) = (&f.elem_e[1..n], &f.elem_p[1..n]);
        let (eq, er) = (&f.elem_q[1..n], &f.elem_r[1..n]);
        let ts = &w.tau_shear[1..n];
        let (m1, m0) = (&w.moment[2..=n], &w.moment[1..n]);
        let wr = &mut w.tau[1..n];
        let et = &w.ext_tau[1..n];
        let wre = &mut w.work_ext_elem[1..n];
        for j in 0..ne {
            let w0 = omega[j];
            // Couple dl0 (n2 nu1 - n1 nu2) + m_{e+1} - m_e (see element_couple) + tau^ext_e.
            let mut te = ts[j] + m1[j] - m0[j];
            if EXT {
                te += et[j];
            }
            let nw = ee[j] * w0 + ep[j] * te;
            let iw = eq[j] * w0 + er[j] * te;
            wr[j] = te * iw;
            if EXT {
                wre[j] = et[j] * iw;
            }
            omega[j] = nw;
        }
        drift.omega_max = max_abs(omega);
        book.force_work += sum(wd) + sum(wr);
        book.ledger.dissipated_drag += sum(wg);
        if EXT {
            book.ledger.external_work += sum(we) + sum(wre);
        }
    }
}

/// Total force, and its drag part, on node i >= 1:
/// F_i = n_i - n_{i-1} + (F^d_{i-1} + F^d_i) (n_N = 0, the free tip, F^d_N = 0; the F^d are half
/// element drag forces). Returns [Fx, Fy, Fdrag_x, Fdrag_y] [N].
#[inline(always)]
fn node_force(nx: &[f64], ny: &[f64], fdx: &[f64], fdy: &[f64], i: usize) -> [f64; 4] {
    let gx = fdx[i - 1] + fdx[i];
    let gy = fdy[i - 1] + fdy[i];
    [nx[i] - nx[i - 1] + gx, ny[i] - ny[i - 1] + gy, gx, gy]
}

/// Couple on element e >= 1: dl0 (n2 nu1 - n1 nu2) + m_{e+1} - m_e [N m].
#[inline(always)]
fn element_couple(tau_shear: &[f64], moment: &[f64], e: usize) -> f64 {
    tau_shear[e] + moment[e + 1] - moment[e]
}

/// Sum with four partial sums (vectorisable without reassociation flags).
#[inline(always)]
fn sum(v: &[f64]) -> f64 {
    let mut a = [0.0f64; 4];
    let mut it = v.chunks_exact(4);
    for c in &mut it {
        for k in 0..4 {
            a[k] += c[k];
        }
    }
    let mut s = (a[0] + a[1]) + (a[2] + a[3]);
    for x in it.remainder() {
        s += x;
    }
    s
}

/// sum_i a_i b_i c_i with four partial sums.
#[inline(always)]
fn dot3(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let n = a.len().min(b.len()).min(c.len());
    let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for j in 0..chunks {
        for k in 0..4 {
            let i = 4 * j + k;
            acc[k] += a[i] * b[i] * c[i];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..n {
        s += a[i] * b[i] * c[i];
    }
    s
}

/// True when every entry is finite: the four partial sums of v_i * 0 are NaN exactly when some
/// v_i is NaN or infinite (a loop that vectorises, unlike an early exit).
#[inline(always)]
fn all_finite(v: &[f64]) -> bool {
    let mut a = [0.0f64; 4];
    let mut it = v.chunks_exact(4);
    for c in &mut it {
        for k in 0..4 {
            a[k] += c[k] * 0.0;
        }
    }
    let mut s = (a[0] + a[1]) + (a[2] + a[3]);
    for x in it.remainder() {
        s += x * 0.0;
    }
    !s.is_nan()
}

/// max_i |v_i| with four partial maxima. NaNs are skipped: a NaN angular velocity propagates
/// into the angle and frame through either drift path and is caught by the divergence check.
#[inline(always)]
fn max_abs(v: &[f64]) -> f64 {
    let mut a = [0.0f64; 4];
    let mut it = v.chunks_exact(4);
    for c in &mut it {
        for k in 0..4 {
            let x = c[k].abs();
            a[k] = if x > a[k] { x } else { a[k] };
        }
    }
    let mut m = a[0].max(a[1]).max(a[2].max(a[3]));
    for x in it.remainder() {
        m = m.max(x.abs());
    }
    m
}
