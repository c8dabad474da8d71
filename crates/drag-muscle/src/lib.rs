//! # drag-muscle
//!
//! Pointwise physical laws of the bendprop models, in rod-core quantities only (no model types):
//!
//! - [`activation`]: the activation u(s, t) in [0, 1] ([`activation::Activation`]) and the
//!   paper's stiffening wave u = beta(t) (1 - 1/(1 + exp(-a (s - alpha(t))))) (eq.
//!   stiffening_wave, a = 200 1/m);
//! - [`rigidity`]: muscle stiffening (EA)^eff = EA (1 + zeta1 u), (EI)^eff = EI (1 + zeta2 u) and
//!   the rigidity energy density of Proposition 1;
//! - [`drag`]: quadratic (Yekutieli) fluid drag and its Rayleigh function (n = 3);
//! - [`damping`]: linear viscous damping with coefficient profiles c0 (r/r_base)^p and its
//!   Rayleigh function (n = 2).
//!
//! Each model (full rod, ROM) writes the thin adapter that integrates these laws over its own
//! discretisation.

pub mod activation;
pub mod damping;
pub mod drag;
pub mod error;
pub mod rigidity;

pub use activation::{
    Activation, ActivationLaw, NoActivation, NodeActivation, Schedule, StiffeningWave, WaveNodes,
    WaveSnapshot,
};
pub use damping::{DampingLaw, DampingProfile, FnDamping, LinearDamping};
pub use drag::QuadraticDrag;
pub use error::LawError;
pub use rigidity::RigidityModel;
