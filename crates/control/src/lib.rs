//! # control
//!
//! Designing the stiffening wave with the reduced-order model (ROM), above the models and the
//! scenario layer:
//!
//! - [`family`]: parametrised activations (piecewise-linear alpha and beta on K knots, the
//!   constant-speed wave, a bell-shaped front speed), each a `drag_muscle::StiffeningWave`,
//!   and their feasible sets;
//! - [`sensitivity`]: exact gradients of ROM runs by forward sensitivities on bend-rom's
//!   exact Jacobian, including the det M stop time;
//! - [`target`]: target trajectories (t, mu, eps) with weights, read and validated;
//! - [`optim`]: a projected Levenberg-Marquardt method for bounded least squares;
//! - [`track`]: fitting the controls to a target trajectory;
//! - [`deliver`]: carrying the bend to a target position by a final time with a sharpness
//!   floor at the least effort (SQP over [`qp`]'s interior-point QPs, or an augmented
//!   Lagrangian with projected BFGS), and the constant-speed map it is compared with;
//! - [`qp`]: dense convex quadratic programs (clarabel's interior-point method);
//! - [`report`]: the files and `summary.json` objects of a control folder;
//! - [`study`]: one `track` or `deliver` request from a scenario to its folder's contents
//!   (checks, starting point, optimisation, both models, `summary.json`), shared by the CLI
//!   and the Python bindings;
//! - [`mpc`]: model-predictive control of the full rod with the ROM (state estimate from the
//!   full rod's projection, receding-horizon re-optimisation, the applied history): tracking
//!   a target ([`mpc::mpc`]) or re-solving a delivery over the shrinking window to its
//!   deadline ([`mpc::mpc_deliver`]).
//!
//! ```no_run
//! use control::family::{Controls, Family};
//! use control::sensitivity::{Integration, RomProblem};
//! let sc = scenario::Scenario::builtin("bend-propagation")?;
//! let prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?)?;
//! let c = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5])?;
//! let ev = prob.run(&c, &[0.5, 1.0], 1.25, true, &Integration::default())?;
//! println!("d eps(1 s)/d v0 = {} 1/m per m/s", ev.s_at(1, 1)[1]);
//! # Ok::<(), control::ControlError>(())
//! ```

// `!(x > 0.0)` is the house's NaN-rejecting test (a NaN fails every comparison).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod deliver;
pub mod error;
pub mod family;
pub mod mpc;
pub mod optim;
pub mod qp;
pub mod report;
pub mod sensitivity;
pub mod study;
pub mod target;
pub mod track;

pub use deliver::{deliver, DeliverMethod, DeliverOptions, DeliverResult, Delivery};
pub use error::{ControlError, Result};
pub use family::{Controls, Family, FeasibleSet, Limits};
pub use mpc::{mpc, MpcOptions, MpcResult};
pub use sensitivity::{Evaluation, Integration, Method, RomProblem};
pub use study::{
    deliver_scenario, track_scenario, DeliverRequest, DeliverStudy, TrackRequest, TrackStudy,
};
pub use target::Target;
pub use track::{track, TrackOptions, TrackResult};
