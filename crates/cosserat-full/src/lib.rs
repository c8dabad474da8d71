//! # cosserat-full
//!
//! The paper's full-order model (Section II, Table I): a discretised planar Cosserat rod
//! (extensible, shearable, tapered) with muscle stiffening, quadratic drag and linear damping,
//! integrated by the splitting schemes of rod-core with the damping integrated exactly inside
//! every kick, and with exact energy bookkeeping
//! E(t) - E(0) = W_muscle + W_ext - D_damping - D_drag (to the order of the splitting).
//!
//! - [`config`]: [`FullModelConfig`] (serde, validated) and the scenario presets;
//! - [`state`]: [`RodState`], nodes (x, y, vx, vy) and elements (theta, frame, omega);
//! - [`rod`]: [`FullRod`], the discrete potential V(q), its exact gradient, the drift and the
//!   exact-damping kick ([`rod_core::integrate::SplitSystem`]);
//! - [`forcing`]: activation, drag and damping adapters from drag-muscle;
//! - [`boundary`]: clamped base, free tip, pure-bending initial condition;
//! - [`simulate()`]: the run loop, samples, divergence detection.
//!
//! ```
//! use cosserat_full::{simulate, FullModelConfig};
//! use std::sync::atomic::AtomicBool;
//! let cfg = FullModelConfig::bend_propagation().with_t_end(0.01);
//! let run = simulate(&cfg, &mut |_| std::ops::ControlFlow::Continue(()), &AtomicBool::new(false))
//!     .unwrap();
//! assert_eq!(run.stop.as_str(), "completed");
//! assert_eq!(run.samples.len(), 11);
//! ```

pub mod boundary;
pub mod config;
pub mod error;
pub mod forcing;
pub mod rod;
pub mod simulate;
pub mod state;

pub use config::{DivergenceBounds, FullModelConfig, InitialCurvature, StepperId};
pub use error::FullError;
pub use rod::{Energies, EnergyLedger, FullRod};
pub use simulate::{simulate, simulate_rod, Divergence, FullRun, FullSample, StopReason};
pub use state::RodState;
