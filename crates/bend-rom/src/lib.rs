//! # bend-rom
//!
//! The reduced-order model of bend propagation (paper Section III and Appendix A), generic over
//! any [`rod_core::ansatz::CurvatureAnsatz`] with N coordinates (the paper's Lorentzian
//! phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2); its 3-coordinate form with the gain k as a
//! coordinate; any user family — nothing assumes N = 2), any `drag_muscle::ActivationLaw` and
//! any `drag_muscle::DampingLaw`. The entry point is [`simulate()`](fn@simulate).
//!
//! - [`model`]: kinematics at the quadrature nodes, M(q) and dM/dq, V^e, V^r and their
//!   gradients, the drag and damping Rayleigh functions and their generalised forces;
//! - [`kernel`]: the same Euler-Lagrange terms in one fused node sweep laid out for the
//!   vector units (the hot path of a run);
//! - [`jacobian`]: the exact Jacobian df/dy of the Euler-Lagrange system and df/dw for the
//!   stiffening wave's inputs w = (alpha, alpha', beta, beta'), by dual numbers through the
//!   reference passes; [`RomWithJacobian`] hands it to the implicit integrators;
//! - [`dynamics`]: the equations of motion in Euler-Lagrange and Hamiltonian (eq. rom) form as
//!   a [`rod_core::integrate::OdeSystem`], with the det M event and typed faults;
//! - [`config`]: the serde run configuration and the paper's scenarios;
//! - [`simulate`](mod@simulate): a whole run, its samples delivered to an observer, a typed
//!   stop in rod-core's run vocabulary;
//! - [`sweep`]: the control-parameter map (paper Fig. control-param), parallel and shardable.
//!
//! ```no_run
//! use bend_rom::{simulate, RomConfig};
//! use rod_core::ansatz::Lorentzian;
//! use rod_core::run::{CancelToken, Never};
//! let run = simulate(
//!     Lorentzian::new(1.2)?,
//!     &RomConfig::paper_bend_propagation(),
//!     &mut Never,
//!     &CancelToken::new(),
//! )?;
//! println!("{} at t = {} s", run.stop.id(), run.t_reached);
//! # Ok::<(), bend_rom::RomError>(())
//! ```

pub mod config;
pub mod dynamics;
pub mod error;
pub mod fastmath;
pub mod jacobian;
pub mod kernel;
pub mod linalg;
pub mod model;
pub mod simulate;
pub mod sweep;

pub use config::{AnsatzChoice, EquationForm, IntegratorConfig, QuadratureConfig, RomConfig};
pub use dynamics::{Fault, RomSystem};
pub use error::RomError;
pub use jacobian::{JacobianError, RomJacobian, RomWithJacobian, ThirdOrderAnsatz};
pub use kernel::LagrangeRhs;
pub use model::{Configuration, RomModel, RomPhysics, Velocity};
pub use rod_core::run::{CancelToken, Divergence, RunStats, StopReason};
pub use simulate::{simulate, RomRun, RomSample};
