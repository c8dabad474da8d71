//! # cosserat-full
//!
//! The paper's full-order model (Section II, Table I): a discretised planar Cosserat rod
//! (extensible, shearable, tapered) with muscle stiffening, quadratic drag and linear damping,
//! integrated by the splitting schemes of rod-core with the damping integrated exactly inside
//! every kick, and with exact energy bookkeeping
//!
//! E(t) - E(0) = W_muscle + W_ext - D_damping - D_drag   (to the order of the splitting),
//!
//! E = T + V^e + V^r the kinetic, elastic and muscle (rigidity) energies.
//!
//! It is an open library: any activation u(s, t) ([`drag_muscle::ActivationLaw`]: none, the
//! paper's stiffening wave on its fast path, or any [`drag_muscle::Activation`]), any damping
//! profile ([`drag_muscle::DampingLaw`]: the power-law presets of
//! [`rod_core::params::DampingParams`] or any [`drag_muscle::DampingProfile`]), and any
//! external load as a [`Forcing`] plug-in (built-ins [`Gravity`] with buoyancy and
//! [`TipLoad`]), whose work the kick books in the ledger as `external_work`. Runs speak
//! rod-core's run vocabulary, shared with the ROM: [`rod_core::run::StopReason`],
//! [`rod_core::run::RunStats`], a [`rod_core::run::CancelToken`] read at every step and an
//! observer ([`rod_core::run::Observe`], any `FnMut(&FullSample) -> ControlFlow<()>`).
//!
//! - [`config`]: [`FullModelConfig`] (serde, validated) and the scenario presets;
//! - [`state`]: [`RodState`], nodes (x, y, vx, vy) and elements (theta, frame, omega);
//! - [`rod`]: [`FullRod`], the discrete potential V(q), its exact gradient, the drift and the
//!   exact-damping kick ([`rod_core::integrate::SplitSystem`]);
//! - [`forcing`]: the [`Forcing`] trait and its built-ins, and the adapters of drag-muscle's
//!   laws (activation, drag, damping) to the discrete rod;
//! - [`boundary`]: clamped base, free tip, pure-bending initial condition;
//! - [`simulate()`]: the run (through rod-core's split driver), samples, divergence detection;
//! - [`stability`]: the stable-step estimate [`FullRod::stable_dt`] and the `auto` step;
//! - [`ode`]: the rod as a first-order system ([`ode::FullRodOde`]) for Runge-Kutta methods,
//!   with its banded Jacobian.
//!
//! A run of the paper's bend propagation with gravity (in sea water) and a user forcing, a
//! spring pulling the tip towards a point, whose work closes the energy balance:
//!
//! ```
//! use cosserat_full::{simulate, FullModelConfig, FullSample, Forcing, Gravity, Loads, RodView};
//! use rod_core::run::CancelToken;
//! use std::ops::ControlFlow;
//!
//! /// F = -k (r_tip - anchor) on the tip node [N].
//! struct TipSpring {
//!     k: f64,
//!     anchor: [f64; 2],
//! }
//! impl Forcing for TipSpring {
//!     fn apply(&self, _t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>) {
//!         let [x, y] = rod.tip();
//!         let f = [-self.k * (x - self.anchor[0]), -self.k * (y - self.anchor[1])];
//!         loads.add_force(rod.n_elements(), f);
//!     }
//! }
//!
//! let cfg = FullModelConfig::bend_propagation()
//!     .with_t_end(0.02)
//!     .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap())
//!     .with_forcing(TipSpring { k: 0.05, anchor: [-0.1, 0.0] });
//! let run = simulate(&cfg, &mut |_: &FullSample| ControlFlow::Continue(()), &CancelToken::new())
//!     .unwrap();
//! assert_eq!(run.stop.id(), "completed");
//! assert_eq!(run.samples.len(), 21);
//! let (first, last) = (&run.samples[0], run.samples.last().unwrap());
//! assert!(last.external_work != 0.0);
//! assert!(last.balance_residual(first).abs() < 1e-5 * first.energy());
//! ```

pub mod boundary;
pub mod config;
pub mod error;
pub mod forcing;
pub mod ode;
pub mod rod;
pub mod simulate;
pub mod stability;
pub mod state;

pub use config::{DivergenceBounds, FullModelConfig, InitialCurvature, StepperId};
pub use error::FullError;
pub use forcing::{Forcing, Gravity, Loads, RodView, TipLoad};
pub use rod::{Energies, EnergyLedger, FullRod, RodCoefficients, Survey};
/// rod-core's run vocabulary ([`run::StopReason`], [`run::Divergence`], [`run::RunStats`],
/// [`run::CancelToken`], [`run::Observe`]), re-exported: the same types the ROM uses.
pub use rod_core::run;
pub use simulate::{simulate, simulate_rod, FullRun, FullSample};
pub use state::RodState;
